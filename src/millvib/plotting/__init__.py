"""Figures: data in, a matplotlib ``Figure`` out (never pyplot state); no physics here.

Modules: ``run`` (Fig. 5 pair: displacement and labelled spectrum of one run), ``waterfall``
(Figs. 8-19), ``indicators`` (Fig. 20), ``design`` (Fig. 21), ``preload`` (the preload
sensitivity study), ``release`` (Fig. 2), ``labels`` (placing text labels inside the axes
without overlaps) and ``dataset`` (the figure of a saved result file).
"""
