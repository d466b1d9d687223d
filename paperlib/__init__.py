"""paperlib: helpers that reproduce Xie & Yao, IMECE2005-81313.

One module per concern of the paper:

- :mod:`paperlib.beam`        flexible beam on a translating base (section 2, eq. 1-17, Table 1)
- :mod:`paperlib.weights`     frequency weights W_f, T_id, W_r, W_u, W_s, W_T (section 6)
- :mod:`paperlib.plant`       generalized plant of Figs. 2-3, eq. (18)-(23), and its "reading" options
- :mod:`paperlib.synthesis`   LMI synthesis: H-inf, H2, mixed H2/H-inf, scaled Lyapunov (sections 4-5)
- :mod:`paperlib.norms`       H-inf / H2 norms and closed-loop verification
- :mod:`paperlib.sweeps`      Pareto sweep (Fig. 4) and alpha search
- :mod:`paperlib.simulation`  time responses (Figs. 5-7)
- :mod:`paperlib.reference`   the paper's numbers with source and tolerance
- :mod:`paperlib.figures`     deterministic figure saving
"""
