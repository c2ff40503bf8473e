"""Analysis of a simulated run-up: the array functions of :mod:`millvib.analysis.orders`.

They live in the analysis layer so that the diagnosis of a measured run-up
(:mod:`millvib.diagnosis.runup`) uses the same short-time spectrum, angle resampling, order
spectrum and order tracking; this module keeps the run-up package's names.
"""

from millvib.analysis.orders import (
    AngleSignal,
    OrderAnalysis,
    Spectrogram,
    Track,
    analyse_orders,
    line_orders,
    order_spectrum,
    resample_to_angle,
    spectrogram,
    track_order,
)

__all__ = ["AngleSignal", "OrderAnalysis", "Spectrogram", "Track", "analyse_orders",
           "line_orders", "order_spectrum",
           "resample_to_angle", "spectrogram", "track_order"]
