"""Parameter estimation for complementarity systems: measured trajectories in, parameters out.

The model is a one-phase :class:`~toolkit.problem.Problem` whose dynamics depend on bounded
parameters ``p``. Each experiment gets its own copy of the states, algebraic variables and
inputs (the problem's controls become per-experiment input signals, fixed to the applied
input), all copies share ``p``, and the experiments are solved as one NLP with the dynamics
and the complementarity constraints as constraints (relaxed and homotoped by
:mod:`toolkit.solve`). Initial states are free (estimated with ``p``) unless the model
declares an initial value (e.g. for an auxiliary state).

nRMSE (normalised root-mean-square error) of an experiment: for every observed scalar signal
``j`` (a state entry), ``RMSE_j = sqrt(mean_k (x_model_jk - y_jk)^2)`` over the K data
samples, divided by the range ``max_k y_jk - min_k y_jk`` of the observed signal; the
experiment's nRMSE is the mean over its signals. The NLP minimises the smooth surrogate
``sum_e mean_j RMSE_j^2 / range_j^2`` (the mean squared normalised error; its samples at
``t_1 .. t_K-1``, the implicit-Euler running-cost nodes).
"""

from toolkit.estimation.data import EstimationResult, Experiment, nrmse
from toolkit.estimation.estimator import Estimator, default_options, estimate

__all__ = ["EstimationResult", "Estimator", "Experiment", "default_options", "estimate", "nrmse"]
