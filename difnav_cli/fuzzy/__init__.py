"""Fuzzy covariance engine: membership shapes, zero-order Takagi-Sugeno pieces, the Supervisor."""

from difnav_cli.fuzzy.engine import CONJUNCTIONS, fuzzy_mean
from difnav_cli.fuzzy.membership import SHAPES, Shape, make_shape
from difnav_cli.fuzzy.spec import FuzzyInput, FuzzySet, FuzzySpec, RuleTable
from difnav_cli.fuzzy.supervisor import INPUTS, Supervisor

__all__ = ["CONJUNCTIONS", "fuzzy_mean", "SHAPES", "Shape", "make_shape", "FuzzyInput", "FuzzySet",
           "FuzzySpec", "RuleTable", "INPUTS", "Supervisor"]
