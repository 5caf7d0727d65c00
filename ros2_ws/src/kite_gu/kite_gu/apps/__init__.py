"""Executables of kite_gu (console scripts installed to lib/kite_gu, run by ``ros2 run``)."""
