"""A PD controller on the two-link arm as a plug-in: --controllers examples/pd_controller.py:make_controller"""
import numpy as np


class ArmPD:
    name = "arm-pd"                                                 # its row in the report

    def __init__(self, torque_limit, kp=(2000.0, 800.0), kd=(150.0, 60.0)):
        self.per_nm = 1.0 / np.asarray(torque_limit, dtype=float)   # action per N·m
        self.kp, self.kd = np.asarray(kp), np.asarray(kd)          # N·m/rad, N·m·s/rad

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        e, de = obs[..., 4:6] - obs[..., 0:2], obs[..., 6:8] - obs[..., 2:4]   # reference − measured
        return np.clip((self.kp * e + self.kd * de) * self.per_nm, -1, 1).astype(np.float32), state


def make_controller(env):
    return ArmPD(env.unwrapped.torque_limit)


make_controller.env_ids = ["TwoLinkArmTracking-v0"]                 # the env ids it supports
