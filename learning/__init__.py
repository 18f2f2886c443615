"""The pure causal-learning core (paper 001, section III b-d): hypothesis pools from
demonstrations, exact noise-aware Bayesian belief, information gain, voting and
explanations. numpy only; nothing here knows of HTTP or databases."""

#: The paper's decision threshold (Fig. 8): a third of the model weight must agree.
#: (Here, where importing it loads nothing: the command line's defaults read it.)
DEFAULT_THRESHOLD = 0.33
