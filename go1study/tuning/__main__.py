"""``python -m go1study.tuning``: see :mod:`go1study.tuning.cli`."""

from go1study.tuning.cli import main

if __name__ == "__main__":
    main()
