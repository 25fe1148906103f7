# The 5 training layouts of the paper's 5-layout setting (a prefix of the 40-map list).
# Compact interior rows (top -> bottom = layout rows i = 1..4, '#' wall, 'O' open); the 6x6 key adds the
# wall border. Decoded from the reference's presaved map file (docs/reference_implementation.md section 5.3), in index order.
name: train_5
source: vladisai/PLDM pldm_envs/diverse_maze/presaved_datasets/5maps/train_maps.pt
layouts:
  - "####/#OOO/OO#O/#O#O"  # 0
  - "OO##/#OOO/OOOO/OO##"  # 1
  - "#OO#/OOOO/##OO/##OO"  # 2
  - "O###/OOOO/O##O/OO##"  # 3
  - "##OO/##O#/#OOO/#OO#"  # 4
