# expect: impossible_plant.yaml:4: plant.mass_kg: must be > 0
name: impossible-plant
plant:
  mass_kg: -0.5
