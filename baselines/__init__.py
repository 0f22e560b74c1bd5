"""Hand-designed baselines for the snake_gym tasks: the paper's fixed-offset controllers as policies with
stable-baselines3's ``predict`` (``baselines/policies.py`` is the manual).

    >>> import gymnasium as gym, snake_gym
    >>> from baselines import PositionCompliance
    >>> policy = PositionCompliance()                       # the paper's IV-B: rho_A = 0.1, rho_phi = 0.05 rad
    >>> env = gym.make("SnakeGym/PoleHeld-v0", **policy.env_kwargs)
    >>> obs, info = env.reset(seed=0)
    >>> action, _ = policy.predict(obs)
"""

from baselines.policies import CurvatureCompliance, FixedOffsets, OpenLoopPolicy, PositionCompliance

#: The paper's three controllers at their defaults, by name.
PAPER_BASELINES = {
    "open loop": OpenLoopPolicy,
    "IV-A curvature compliance": CurvatureCompliance,
    "IV-B position compliance": PositionCompliance,
}

__all__ = ["PAPER_BASELINES", "CurvatureCompliance", "FixedOffsets", "OpenLoopPolicy", "PositionCompliance"]
