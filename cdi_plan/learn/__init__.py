"""Lifted operator learning from symbolic transitions."""

from cdi_plan.learn.constraints import constrain
from cdi_plan.learn.learner import LearnerConfig, Mode, OperatorLearner
from cdi_plan.learn.report import LearningReport, OperatorReport

__all__ = [
    "LearnerConfig",
    "LearningReport",
    "Mode",
    "OperatorLearner",
    "OperatorReport",
    "constrain",
]
