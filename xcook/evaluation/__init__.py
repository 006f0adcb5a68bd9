"""How well the mind model predicts recorded humans: replay of logs through the runtime, the
baselines, evaluation and fitting, and their reports."""
