# The 40 training layouts.
# Compact interior rows (top -> bottom = layout rows i = 1..4, '#' wall, 'O' open); the 6x6 key adds the
# wall border. Decoded from the reference's presaved map file (docs/reference_implementation.md section 5.3), in index order.
name: train_40
source: vladisai/PLDM pldm_envs/diverse_maze/presaved_datasets/40maps/train_maps.pt
layouts:
  - "####/#OOO/OO#O/#O#O"  # 0
  - "OO##/#OOO/OOOO/OO##"  # 1
  - "#OO#/OOOO/##OO/##OO"  # 2
  - "O###/OOOO/O##O/OO##"  # 3
  - "##OO/##O#/#OOO/#OO#"  # 4
  - "#OO#/O#OO/OOOO/O#O#"  # 5
  - "O##O/O#OO/OOOO/O#O#"  # 6
  - "OOO#/##OO/#OO#/OOO#"  # 7
  - "###O/OOOO/#O#O/#O##"  # 8
  - "####/#OOO/##O#/OOOO"  # 9
  - "OOO#/OO##/#O##/#OOO"  # 10
  - "OOO#/O#OO/OOO#/##O#"  # 11
  - "####/###O/OO#O/OOOO"  # 12
  - "OO##/OOO#/#OO#/#OOO"  # 13
  - "OOOO/OO#O/O##O/####"  # 14
  - "OO#O/#OOO/##O#/#OOO"  # 15
  - "###O/OOOO/O#O#/O#OO"  # 16
  - "##OO/OOOO/#O##/#OOO"  # 17
  - "O##O/OOOO/##O#/#OO#"  # 18
  - "OOOO/O#OO/OO##/O###"  # 19
  - "O##O/OOOO/#O##/#OOO"  # 20
  - "#OOO/##O#/##OO/OOOO"  # 21
  - "O#O#/OOO#/#OOO/###O"  # 22
  - "####/OOOO/O#O#/#OOO"  # 23
  - "O###/OO##/O#O#/OOOO"  # 24
  - "#OOO/OOO#/O#O#/O#OO"  # 25
  - "##O#/O#OO/O#O#/OOO#"  # 26
  - "#O##/OOO#/O#OO/OOO#"  # 27
  - "##OO/OOO#/#OO#/##O#"  # 28
  - "#OOO/OO##/#OO#/OOO#"  # 29
  - "##O#/##OO/OOOO/#O##"  # 30
  - "##OO/###O/#O#O/OOOO"  # 31
  - "OOO#/O#O#/#OO#/##O#"  # 32
  - "O#OO/O#OO/OOO#/####"  # 33
  - "OO#O/OO#O/OOOO/O###"  # 34
  - "###O/#O#O/OOOO/##OO"  # 35
  - "###O/OOOO/O##O/###O"  # 36
  - "#O##/OOO#/O#O#/OOOO"  # 37
  - "##O#/OOO#/O#O#/OOO#"  # 38
  - "OOOO/OO##/#OOO/OOO#"  # 39
