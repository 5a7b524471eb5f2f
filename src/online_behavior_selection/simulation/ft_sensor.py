"""The wrist FT sensor's measurement model on top of the physics: white noise, an optional
random-walk bias drift, scripted bias steps and saturation. Seeded, so runs repeat exactly."""

import numpy as np


class FtSensorModel:
    def __init__(self, params, seed):
        self.p = params
        self.rng = np.random.default_rng([seed, 7])
        self.drift = np.zeros(6)
        self.scripted_bias = np.zeros(6)

    def measure(self, force, torque, dt):
        """Wrench (6,) as published: physics load + bias + noise, force saturated."""
        p = self.p
        if p.bias_drift_std > 0.0:
            self.drift[:3] += self.rng.normal(0.0, p.bias_drift_std * np.sqrt(dt), 3)
        noise = np.concatenate(
            [
                self.rng.normal(0.0, p.force_noise_std, 3),
                self.rng.normal(0.0, p.torque_noise_std, 3),
            ]
        )
        w = np.concatenate([force, torque]) + self.drift + self.scripted_bias + noise
        w[:3] = np.clip(w[:3], -p.saturation, p.saturation)
        return w
