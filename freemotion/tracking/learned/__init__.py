"""The learned tracker: ControlVAE-style policy and world model, training, distillation, PPO."""
