"""Views of episodes and runs: matplotlib plots and Foxglove scene messages."""
