"""Phase 1 observation datasets: collection from a registered env, pre-processing, episode-wise splits."""
