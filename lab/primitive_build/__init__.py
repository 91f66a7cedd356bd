"""Building the behaviour-primitive library of paper §4.3.1 offline: CasADi (IPOPT solves, CVODES verifies)."""
