"""The hybrid tests' broker fixture (tests/mqtt_broker.py)."""

from mqtt_broker import broker  # noqa: F401  (a pytest fixture)
