"""The examples in the docstrings, run against the installed package."""

import doctest
import importlib
import pkgutil

import pytest

import flowthreshold as ft

MODULES = [info.name for info in pkgutil.walk_packages(ft.__path__, "flowthreshold.")
           if not info.name.endswith("__main__")]


@pytest.mark.parametrize("name", ["flowthreshold", *MODULES])
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.failed == 0
