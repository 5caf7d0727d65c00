"""``python -m kite_gu.apps.reproduce``: :func:`kite_gu.apps.reproduce.main`."""

import sys

from kite_gu.apps.reproduce import main

if __name__ == "__main__":
    sys.exit(main())
