"""``python -m kite_gu.apps.envelope``: :func:`kite_gu.apps.envelope.main`."""

import sys

from kite_gu.apps.envelope import main

if __name__ == "__main__":
    sys.exit(main())
