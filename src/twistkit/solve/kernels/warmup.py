"""``python -m twistkit.solve.kernels.warmup``: compile the kernels once after installing.

Runs :func:`twistkit.solve.kernels.warm_up` and prints the seconds per entry point as JSON.
"""

from __future__ import annotations

import json

from twistkit.solve.kernels import warm_up


def main() -> int:
    """Compile (or load) the kernels and build the native library; print the timings."""
    print(json.dumps({k: round(v, 3) for k, v in warm_up().items()}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
