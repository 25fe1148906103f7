# The 40 held-out evaluation layouts (generated with the 40 training layouts excluded: no overlap).
# Compact interior rows (top -> bottom = layout rows i = 1..4, '#' wall, 'O' open); the 6x6 key adds the
# wall border. Decoded from the reference's presaved map file (docs/reference_implementation.md section 5.3), in index order.
name: eval_40
source: vladisai/PLDM pldm_envs/diverse_maze/presaved_datasets/40maps_eval/train_maps.pt
layouts:
  - "#O##/OOOO/OO#O/OO#O"  # 0
  - "#OO#/#OO#/OOOO/#O#O"  # 1
  - "OO#O/#O#O/#OOO/#O##"  # 2
  - "#O##/OOOO/O#OO/O#O#"  # 3
  - "OOOO/#O#O/#O#O/OOOO"  # 4
  - "O###/O###/OOO#/#OOO"  # 5
  - "OO#O/OO#O/#OOO/##O#"  # 6
  - "OOOO/#O##/OOO#/OOO#"  # 7
  - "O#OO/O#OO/OOOO/#O##"  # 8
  - "##OO/OOO#/#O##/OO##"  # 9
  - "O#O#/OOOO/OO##/#OO#"  # 10
  - "##OO/#OO#/OOOO/OO#O"  # 11
  - "#OOO/O#OO/OOO#/#O##"  # 12
  - "O#OO/OOOO/###O/###O"  # 13
  - "O#OO/OOOO/O##O/O##O"  # 14
  - "###O/#OOO/###O/#OOO"  # 15
  - "#OO#/#OOO/OO#O/O###"  # 16
  - "O#O#/O#OO/OOOO/#O##"  # 17
  - "OO##/#OO#/#O#O/OOOO"  # 18
  - "OO#O/#O#O/#OOO/#O#O"  # 19
  - "##O#/#OOO/##O#/OOOO"  # 20
  - "OOO#/O#O#/OOO#/O#O#"  # 21
  - "#O##/OOO#/##O#/#OOO"  # 22
  - "#O##/OOOO/OO#O/#O##"  # 23
  - "O##O/OOOO/OO##/#O##"  # 24
  - "#OO#/OOOO/O#OO/##O#"  # 25
  - "OOO#/O###/OOOO/OO##"  # 26
  - "O#OO/O#OO/OOOO/###O"  # 27
  - "#O#O/OOOO/##O#/#OO#"  # 28
  - "####/OOOO/#O#O/##OO"  # 29
  - "##O#/#OO#/OOO#/##OO"  # 30
  - "#OOO/##O#/OOO#/##O#"  # 31
  - "OOOO/O#OO/OOO#/#O##"  # 32
  - "OOO#/#OO#/#O##/#OO#"  # 33
  - "OOO#/#O##/#O#O/#OOO"  # 34
  - "OO#O/#OOO/#OO#/##OO"  # 35
  - "##O#/OOO#/OOOO/#O#O"  # 36
  - "##OO/OOO#/O#OO/O#OO"  # 37
  - "####/OO##/OOOO/O#O#"  # 38
  - "###O/O#OO/OOO#/O#O#"  # 39
