"""The paper's study: its claims and their verdict rules, the figures, the report, ``reproduce``."""
