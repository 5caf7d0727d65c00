"""Where parameter defaults come from: the source strings that records of several domains
cite (a field's ``source``, docs/parameters.md).
"""

PAPER_SYS = "paper, tab:system_params"
PAPER_CTRL = "paper, tab:control_params_Ctrl"
#: a value chosen for this model where the paper gives none or its value does not carry over
TUNED = "chosen in this model (docs/control.md)"
