"""Test helpers importable from any test module (`from helpers.datasets import ...`; pyproject.toml puts tests/ on
the path: conftest modules cannot be imported under --import-mode=importlib, and site-packages already holds a
package named `tests`)."""
