- - demo_losses
  - pretrain: 0.08446417190134525
    dagger_1: 0.09401606336236
    dagger_2: 0.0981521674245596
    dagger_3: 0.1001624370366335
    dagger_4: 0.10188318975269794
    dagger_5: 0.10721118427813053
    dagger_6: 0.1129674281924963
    dagger_7: 0.11471959315240383
    dagger_8: 0.11953110508620739
- - demonstration_episodes
  - 480
- - kept
  - dagger_3
- - validation
  - pretrain:
      return: 14064.099425915623
      fairness_ue: 0.8741365588011384
    dagger_1:
      return: 14454.646640612813
      fairness_ue: 0.8580427289714316
    dagger_2:
      return: 13891.322707017516
      fairness_ue: 0.8637837829541128
    dagger_3:
      return: 14806.055832852828
      fairness_ue: 0.8580157239182753
    dagger_4:
      return: 14306.606671239686
      fairness_ue: 0.8497340643854916
    dagger_5:
      return: 14243.238820947861
      fairness_ue: 0.83451741925196
    dagger_6:
      return: 14144.248137476363
      fairness_ue: 0.858852128090397
    dagger_7:
      return: 14315.608215446473
      fairness_ue: 0.8549756315779268
    dagger_8:
      return: 14124.530159834907
      fairness_ue: 0.8513545278039494
