- - demo_losses
  - pretrain: 0.08062483236193657
    dagger_1: 0.09328406281769276
    dagger_2: 0.09745493791997432
    dagger_3: 0.100330441147089
    dagger_4: 0.10052300222218037
    dagger_5: 0.10650917805731297
    dagger_6: 0.11117497079074383
    dagger_7: 0.11696202971041203
    dagger_8: 0.1219841855019331
- - demonstration_episodes
  - 480
- - kept
  - dagger_1
- - validation
  - pretrain:
      return: 13471.562584586369
      fairness_ue: 0.879983719752877
    dagger_1:
      return: 14286.989227820648
      fairness_ue: 0.8536795838619928
    dagger_2:
      return: 13336.66098929118
      fairness_ue: 0.8380221045254308
    dagger_3:
      return: 13238.23448167851
      fairness_ue: 0.8340696268193973
    dagger_4:
      return: 13469.96016263722
      fairness_ue: 0.8553552901409702
    dagger_5:
      return: 13242.562549710525
      fairness_ue: 0.8669301074331146
    dagger_6:
      return: 13621.467872460946
      fairness_ue: 0.8578269515190527
    dagger_7:
      return: 12703.939211019908
      fairness_ue: 0.8775535019721733
    dagger_8:
      return: 13056.173821388658
      fairness_ue: 0.866344331690812
