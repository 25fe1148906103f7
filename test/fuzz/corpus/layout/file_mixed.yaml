name: two
description: "a key and a compact entry"
layouts:
  - "######\\######\\##OOO#\\#OO#O#\\##O#O#\\######"
  - "OO##/#OOO/OOOO/OO##"
