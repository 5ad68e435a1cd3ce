import pytest

# The shared page checks assert too: rewrite them for pytest's detailed messages.
pytest.register_assert_rewrite("tests.optimization.report.pages")
