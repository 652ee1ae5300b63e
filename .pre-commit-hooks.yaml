- id: rigcheck
  name: rigcheck
  description: Lint rigs, skins and clips in glTF, USD, FBX, BVH and SMD assets (a changed .bin or image lints the glTF files that use it).
  entry: rigcheck lint --force-exclude
  language: python
  files: (?i)\.(gltf|glb|usd|usda|usdc|usdz|fbx|bvh|smd|bin|png|jpe?g|webp|ktx2|dds|avif)$
  require_serial: true
- id: rigcheck-fix
  name: rigcheck fix
  description: Apply rigcheck's safe fixes to the staged glTF and USD assets in place (atomically), then lint them; pre-commit fails the commit when a file changed, so that the fixes can be reviewed and staged.
  entry: rigcheck fix --force-exclude
  language: python
  files: (?i)\.(gltf|glb|usd|usda|usdc|usdz|fbx|bvh|smd|bin|png|jpe?g|webp|ktx2|dds|avif)$
  require_serial: true
