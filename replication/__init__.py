"""Executable replication of Stoica & Yaesh (2002), "Jump Markovian-Based Control of
Wing Deployment for an Uncrewed Air Vehicle", J. Guidance, Control, and Dynamics.

One module per section of the Note:

========================  =====================================================
module                    Note
========================  =====================================================
``published``             every printed number, with where and its tolerance
``parameters``            the model's parameters (Table 1, II.B-C, III, IV.B) and readings
``plant``                 Sec. II.B, Table 1: short-period model
``augmentation``          Sec. II.C: servo, integral action, ``A, B, G, L, D``
``markov``                Sec. III: rate matrix ``Q``, ``P(t) = expm(Q t)`` (Fig. 1a)
``theorem``               Sec. III: Eqs. (3)-(6), the Theorem, gains from LMI (5)
``design``                Sec. IV: RC, SDH, MJC
``deterministic``         Sec. IV.A: per-mode H-infinity norms
``stochastic``            Sec. IV.A: Markov-jump bounded-real-lemma level
``simulation``            Sec. IV.B: time responses (Figs. 1b, 1c), duration study
``riccati``, ``sdp``      numerics: Riccati/Hamiltonian checks, SDP scaling and solving
``ledger``, ``figures``   the ledger (built, verified, written) and every figure
``pipeline``, ``cli``     the computation; every command (``python -m replication``)
========================  =====================================================

Around them: ``physical`` (the parameters' physical sense), ``mjls`` and
``numerics`` (the Theorem for any jump system, its certificates),
``forensics`` and ``errata``, ``montecarlo`` and ``sweeps`` (beyond the Note,
each a subpackage), ``files``, ``progress``, ``budget``, ``interrupt`` and
``errors`` (what the command line writes, shows and refuses).
"""

__version__ = "0.1.0"
