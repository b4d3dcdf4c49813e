from sb3_dpg.dpg.dpg import ADPG, ANDPG, DPG, NDPG
from sb3_dpg.dpg.policies import LinearDeterministicPolicy

__all__ = ["ADPG", "ANDPG", "DPG", "NDPG", "LinearDeterministicPolicy"]
