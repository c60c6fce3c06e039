"""divrepro: reproduction of Hong et al. (NeurIPS 2018), Diversity-Driven Exploration."""

__version__ = "0.1.0"
