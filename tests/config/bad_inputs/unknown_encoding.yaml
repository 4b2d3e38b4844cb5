# expect: unknown_encoding.yaml:4: encoding.name: unknown encoding 'cppn'
name: unknown-encoding
encoding:
  name: cppn
