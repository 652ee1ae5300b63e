- id: rigcheck
  name: rigcheck
  description: Lint rigs, skins and clips in glTF and USD assets.
  entry: rigcheck lint --force-exclude
  language: python
  files: \.(gltf|glb|usd|usda|usdc|usdz)$
  require_serial: true
