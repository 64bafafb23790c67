"""``python -m twistkit.solve.kernels.warmup``: compile the kernels once after installing.

Runs :func:`twistkit.solve.kernels.build.warm_up` and prints the seconds per entry point as
JSON.  With ``--background`` it is the detached warm-up that ``twistkit simulate`` starts on
an empty cache (:func:`twistkit.solve.kernels.coldstart.run_background`: serial kernels and
the native library, under a lock, printing nothing).
"""

from __future__ import annotations

import json
import sys

from twistkit.solve.kernels.build import warm_up


def main(argv: list[str] | None = None) -> int:
    """Compile (or load) the kernels and build the native library; print the timings."""
    args = sys.argv[1:] if argv is None else argv
    if args == ["--background"]:
        from twistkit.solve.kernels.coldstart import run_background

        return run_background()
    print(json.dumps({k: round(v, 3) for k, v in warm_up().items()}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
