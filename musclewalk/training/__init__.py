"""Phase 2 training: SB3 PPO with imitation (or AMP) reward, on raw or encoded observations."""
