"""Monte Carlo of the Markov-jump closed loop (3): sample paths, exact moments, energy gain.

The wing state ``theta(t)`` is the Markov chain of Sec. III (rates ``Q``,
1/s; mode 0 = folded = the Note's mode 1, mode 1 = open); the closed loop is
Eq. (3), ``x' = (A_i + B K_i) x + G w``, ``z = (L + D K_i) x``, with
``x = [V_w (ft/s), q (rad/s), delta_e (rad), xi (ft/s)]`` and
``w = [a_zc (ft/s^2), Vw_dist_dot (ft/s^2), q_dist_dot (rad/s^2)]``.

The simulated system
--------------------
Time is a uniform grid ``t_k = k h``. The mode is the chain observed at the
grid, held between grid points: ``theta_k = theta(t_k)`` has exactly the law
of the continuous chain at ``t_k`` (transition matrix ``P = expm(Q h)``,
:func:`sample_modes`), and the plant is in mode ``theta_k`` on
``[t_k, t_k+1)``. Jumps are thus delayed to the next grid point; the exact
continuous-time answer is computed alongside (:func:`continuous_moments`)
to measure what that costs. The disturbance is held constant on each step
(zero-order hold), or it is the continuous linear feedback
``w(t) = F_theta(t) x(t) + v_k`` (:class:`LinearFeedback`). On each step the
state map ``x -> Phi_i x + Gamma_i u`` and the energies ``int |z|^2 dt``,
``int |w|^2 dt`` over the step are exact (matrix exponentials,
:func:`zoh_maps`): no quadrature error, whatever the stiffness (the RC
closed loop has a pole near -3e5 1/s).

What is computed
----------------
* :func:`simulate_paths`: the sample paths, vectorised across paths.
* :func:`exact_second_moments`: ``E|z(t_k)|^2`` and the expected energies of
  the same discretised system, from the mode-conditioned moments
  ``m_i = E[x 1{theta=i}]``, ``M_i = E[x x^T 1{theta=i}]`` (the validation).
* :func:`energy_gain`: the energy gain of the mode-adapted worst-case
  disturbance against the stochastic bounded-real-lemma level of Sec. IV.A
  (:func:`bound_level`: :func:`replication.mjls.attenuation_level`,
  bracketed by two exact proofs), with the exact value of the same ratio
  beside the estimate.
* :func:`random_deployment`: the scenario of Sec. IV.B with the deployment
  instant drawn from the chain.
* :func:`montecarlo`: all of it, JSON-ready, deterministic for a seed.

Layout
------
============================  ==============================================================
module                        what
============================  ==============================================================
``montecarlo.inputs``         the input checks (each names the argument it refuses)
``montecarlo.maps``           exact one-step maps, the disturbances (signal, feedback, policy)
``montecarlo.paths``          the mode process on the grid, the sample paths
``montecarlo.moments``        exact grid and continuous-time moments, the validation
``montecarlo.worstcase``      worst-case feedback, pulse, the energy gain against the level
``montecarlo.deployment``     Sec. IV.B with a random deployment instant
``montecarlo.study``          the study :func:`montecarlo` and its cost estimates
============================  ==============================================================

The command line is :mod:`replication.cli` (``replicate montecarlo``), the figure
:func:`replication.figures.montecarlo_figure`, the progress bar
:class:`replication.progress.ProgressBar`.
"""

from ..lazy import exports

__getattr__, __dir__, __all__ = exports(
    __name__,
    {
        "..progress": ("ProgressBar",),
        ".defaults": ("DEFAULT_PATHS", "DEFAULT_SEED", "DEFAULT_HORIZON", "DEFAULT_STEP", "READING_PATHS", "READING_HORIZON"),
        ".deployment": (
            "QUANTILES",
            "random_deployment",
        ),
        ".maps": (
            "LinearFeedback",
            "ModeMaps",
            "zoh_maps",
            "transition_matrix",
            "mode_maps",
        ),
        ".moments": (
            "VALIDATION_TIMES",
            "Moments",
            "exact_second_moments",
            "continuous_moments",
            "coupled_lyapunov",
            "validate_moments",
        ),
        ".paths": (
            "FLUSH_EVERY",
            "FLUSH_RELATIVE",
            "PathResult",
            "sample_modes",
            "simulate_paths",
        ),
        ".study": (
            "PATH_FLOATS",
            "SECONDS_PER_PATH_STEP",
            "SIGNAL_PATHS_DIVISOR",
            "VALIDATION_HORIZON",
            "montecarlo",
            "study_inputs",
            "load_or_study",
            "estimated_bytes",
            "estimated_seconds",
        ),
        ".worstcase": (
            "EPS_LADDER",
            "FOURTH_MOMENT_MARGIN",
            "PULSE_DURATIONS",
            "GainEstimate",
            "worst_case_feedback",
            "bound_level",
            "moment_rate",
            "choose_eps",
            "pulse_forms",
            "best_pulse",
            "unit_pulse",
            "ratio_estimate",
            "deterministic_signals",
            "energy_gain",
        ),
    },
)
