"""Pure metrics of arrays, below ``runs/`` and ``view/`` (issue 23): no run folder, no plot.

- :mod:`neuroevo.metrics.recruitment`: the recruitment metrics of one traced episode
  (``recruitment_metrics``, Spearman rho and its null, the size-order and random
  assignments);
- :mod:`neuroevo.metrics.order_stats`: Kendall tau_b of size against threshold, its
  exact null, the recruitment range.

``neuroevo.analysis.recruitment`` and ``neuroevo.analysis.order_stats`` re-export them
(the import paths of before).
"""
