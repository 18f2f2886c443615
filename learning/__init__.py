"""The pure causal-learning core (paper 001, section III b-d): hypothesis pools from
demonstrations, exact noise-aware Bayesian belief, information gain, voting and
explanations. numpy only; nothing here knows of HTTP or databases."""
