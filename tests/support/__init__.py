"""What the tests share (docs/testing.md): scenes, the tests' own formulas, results read
and tampered with, engine checks, constructed results, the cross-check's independent
impact and the report's browser. The fixtures are in tests/conftest.py."""
