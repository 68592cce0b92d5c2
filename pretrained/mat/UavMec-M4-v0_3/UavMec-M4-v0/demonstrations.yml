- - demo_losses
  - pretrain: 0.006976783350110054
    dagger_1: 0.015728480499237776
    dagger_2: 0.017698430577293037
    dagger_3: 0.017152238944545387
    dagger_4: 0.016949292281642558
    dagger_5: 0.016195288645103573
    dagger_6: 0.015629200357943775
    dagger_7: 0.014587771724909543
    dagger_8: 0.013321175128221513
    dagger_9: 0.013202851954847574
    dagger_10: 0.015566179621964693
    dagger_11: 0.011447044666856527
    dagger_12: 0.010882453666999936
    dagger_13: 0.011780584678053856
    dagger_14: 0.010788782844319939
    dagger_15: 0.010231854920275509
- - demonstration_episodes
  - 680
- - kept
  - dagger_7
- - validation
  - pretrain:
      return: 13868.201061953901
      fairness_ue: 0.7464053751399776
    dagger_1:
      return: 13919.886223289275
      fairness_ue: 0.8069292347102145
    dagger_2:
      return: 13839.945705011469
      fairness_ue: 0.8078025034770515
    dagger_3:
      return: 16340.919194290129
      fairness_ue: 0.8349183895538629
    dagger_4:
      return: 16107.187105867004
      fairness_ue: 0.8769815602836879
    dagger_5:
      return: 18107.05703524618
      fairness_ue: 0.9021851995350639
    dagger_6:
      return: 16716.054320181
      fairness_ue: 0.8681844532279315
    dagger_7:
      return: 18233.9913667911
      fairness_ue: 0.9034334988241443
    dagger_8:
      return: 17685.334289481085
      fairness_ue: 0.9086021505376344
    dagger_9:
      return: 17729.27980673677
      fairness_ue: 0.8940110810462569
    dagger_10:
      return: 17354.51075553761
      fairness_ue: 0.9004808571801908
    dagger_11:
      return: 17068.504368325797
      fairness_ue: 0.9024447552447552
    dagger_12:
      return: 17757.580597580818
      fairness_ue: 0.9008289611752361
    dagger_13:
      return: 17618.72796681931
      fairness_ue: 0.9018766756032172
    dagger_14:
      return: 17235.416091391726
      fairness_ue: 0.9
    dagger_15:
      return: 17768.478216945587
      fairness_ue: 0.900236748651848
