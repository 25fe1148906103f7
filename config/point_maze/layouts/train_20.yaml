# The 20 training layouts (the first 20 of the 40-map list).
# Compact interior rows (top -> bottom = layout rows i = 1..4, '#' wall, 'O' open); the 6x6 key adds the
# wall border. Decoded from the reference's presaved map file (docs/reference_implementation.md section 5.3), in index order.
name: train_20
source: prefix of 40maps/train_maps.pt (generate_all_datasets_new.sh --map_path 40maps)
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
