- - demo_losses
  - pretrain: 0.013279281440190971
    dagger_1: 0.014491981226019562
    dagger_2: 0.01350148543715477
    dagger_3: 0.013164834841154516
    dagger_4: 0.012295851460658013
    dagger_5: 0.01214270606637001
    dagger_6: 0.012557037093210965
    dagger_7: 0.011814454505220055
    dagger_8: 0.012758989264257252
- - demonstration_episodes
  - 400
- - kept
  - dagger_4
- - validation
  - pretrain:
      return: 10378.757688721857
      fairness_ue: 0.8691428571428571
    dagger_1:
      return: 12084.84568591504
      fairness_ue: 0.8968848114169216
    dagger_2:
      return: 13008.298825458218
      fairness_ue: 0.9113818114190069
    dagger_3:
      return: 12897.068193774638
      fairness_ue: 0.9153640869233702
    dagger_4:
      return: 13016.429623322916
      fairness_ue: 0.91536384096024
    dagger_5:
      return: 12868.042023089201
      fairness_ue: 0.9129277566539924
    dagger_6:
      return: 12875.582348074931
      fairness_ue: 0.9174026472280836
    dagger_7:
      return: 12712.193700526608
      fairness_ue: 0.9123059096176129
    dagger_8:
      return: 13005.484602948869
      fairness_ue: 0.9163950431843785
