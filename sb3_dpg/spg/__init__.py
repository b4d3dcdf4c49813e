from sb3_dpg.spg.policies import LinearGaussianPolicy
from sb3_dpg.spg.spg import ANSPG, ASPG, NSPG, SPG

__all__ = ["ANSPG", "ASPG", "NSPG", "SPG", "LinearGaussianPolicy"]
