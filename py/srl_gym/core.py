"""The native core's public classes (models and their algorithms), re-exported from ``srl_gym._core``."""

from srl_gym._core import Gen3

__all__ = ["Gen3"]
