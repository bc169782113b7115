"""`python -m flapsweep …` and the `flapsweep` script: the command line, run in-process by the
engine (the same code as the `flapsweep` binary: its `main_with`)."""

import sys


def main() -> None:
    from . import _flapsweep

    sys.exit(_flapsweep.main(["flapsweep", *sys.argv[1:]]))


if __name__ == "__main__":
    main()
