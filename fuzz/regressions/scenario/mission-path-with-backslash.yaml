extends: default.yaml
zr300:
  enabled: true
motion:
  mode: scripted
  mission: ../../missions/examplecccccc\cccc...s/hover.yaml
