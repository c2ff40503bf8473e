"""A process that ingests one recording through the library and reports each checkpoint of
its write transaction on stdout (``CHECK label``); at the label given as the fourth argument
it says ``PAUSED label`` and waits for a line on stdin before going on. The tests kill it
while it waits, or release it once another process has started its own transaction.

Usage: python ingest_worker.py DB_URL RECORDING POSITION [PAUSE_LABEL]
"""

from __future__ import annotations

import sys

from millvib.monitor import db, ingest


def main() -> int:
    url, path, position = sys.argv[1:4]
    pause = sys.argv[4] if len(sys.argv) > 4 else None
    engine = db.connect(url)
    record = ingest.analyse_file(path, ingest.Options(fs_hz=25600.0, speed_rpm=1200.0))

    def report(label: str) -> None:
        print(f"CHECK {label}", flush=True)
        if label == pause:
            print(f"PAUSED {label}", flush=True)
            sys.stdin.readline()

    ingest.CHECKPOINT = report
    stored = ingest.store(engine, record, "F1", position)
    print(f"DONE {stored.recording_id} duplicate={stored.duplicate}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
