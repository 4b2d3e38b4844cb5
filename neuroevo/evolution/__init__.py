"""Evolution: algorithms (GA, mu+lambda, CMA-ES, NSGA-II), variation operators, fitness, and the generation loop."""
