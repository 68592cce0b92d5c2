- - demo_losses
  - pretrain: 0.010701049398630858
    dagger_1: 0.019186598593369127
    dagger_2: 0.018253439897671343
    dagger_3: 0.016600260362029075
    dagger_4: 0.017638086006045342
    dagger_5: 0.017750081131234764
    dagger_6: 0.01705541887320578
    dagger_7: 0.014724420886486768
    dagger_8: 0.014049809398129583
    dagger_9: 0.014205626109614969
    dagger_10: 0.011182682681828737
    dagger_11: 0.009952892791479826
    dagger_12: 0.010092582209035755
    dagger_13: 0.009222958330065012
    dagger_14: 0.008693376872688532
    dagger_15: 0.008999436558224262
- - demonstration_episodes
  - 680
- - kept
  - dagger_10
- - validation
  - pretrain:
      return: 10480.002501266477
      fairness_ue: 0.7585975781470008
    dagger_1:
      return: 11100.023708356266
      fairness_ue: 0.88777354062775
    dagger_2:
      return: 11694.410532930355
      fairness_ue: 0.8863897763578275
    dagger_3:
      return: 11752.82163593476
      fairness_ue: 0.8913979618500131
    dagger_4:
      return: 11639.72245822414
      fairness_ue: 0.8901101206082853
    dagger_5:
      return: 11788.548664042457
      fairness_ue: 0.8969404517453798
    dagger_6:
      return: 12030.44449667666
      fairness_ue: 0.9097204734323848
    dagger_7:
      return: 12127.042222488351
      fairness_ue: 0.8939632023868722
    dagger_8:
      return: 11847.041752584642
      fairness_ue: 0.9042544424414113
    dagger_9:
      return: 11937.005936581878
      fairness_ue: 0.9125685279187817
    dagger_10:
      return: 12403.905142067193
      fairness_ue: 0.9314861460957179
    dagger_11:
      return: 12179.767398249638
      fairness_ue: 0.9099409448818898
    dagger_12:
      return: 12015.705520295072
      fairness_ue: 0.9207305936073059
    dagger_13:
      return: 12052.980644475323
      fairness_ue: 0.9186305569749617
    dagger_14:
      return: 12272.01558215358
      fairness_ue: 0.9337069615481277
    dagger_15:
      return: 12029.435729066066
      fairness_ue: 0.9271751843376558
