"""dsctl: a program checker and trace explainer for belief-based Golog programs over noisy robot
models in the logic DS, and for abstractions (refinement mappings) of such models."""

__version__ = "0.1.0"
