"""Analysis of traced episodes: what a controller's motor-unit recruitment looks like.

``neuroevo.metrics.recruitment`` (re-exported as ``neuroevo.analysis.recruitment``) measures one normalised episode trace
(``neuroevo.sim.episode_trace.episode_trace``): recruitment thresholds, size
order (Spearman rho beside its permutation null, pairwise concordance), the
pulse share, rate and duty of each fibre type, rotation in a hold window,
desensitization and force steadiness; definitions in ``docs/recruitment.md``.
NumPy and scipy.stats' ranks; nothing there runs the plant.
"""
