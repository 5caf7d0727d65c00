"""Session-wide checks: the suite runs against the colcon-installed kite_gu package."""

import pytest


def pytest_configure(config: pytest.Config) -> None:
    try:
        import kite_gu  # noqa: F401
    except ImportError as exc:
        pytest.exit(
            f"cannot import kite_gu ({exc}). Run the suite with scripts/test.sh, "
            "or run scripts/setup.sh once and `source env.sh` in this shell first.",
            returncode=pytest.ExitCode.USAGE_ERROR,
        )
