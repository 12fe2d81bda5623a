eocal ceres fit of tests/data/mmt/k_and_e.dat
T   80   3.8334    0.000   0.0000
  IA         -1209.1796     3.81036
  IE           -12.5063     0.30949
  AN            -2.7375     0.35200
  AW            -9.5969     0.34399
  CA            +5.8112     5.53663
  NPAE          +3.6211     4.58656
END
