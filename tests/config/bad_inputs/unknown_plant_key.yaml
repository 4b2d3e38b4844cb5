# expect: unknown_plant_key.yaml:4: plant.k_minimum: unknown key
name: unknown-plant-key
plant:
  k_minimum: 0.3
