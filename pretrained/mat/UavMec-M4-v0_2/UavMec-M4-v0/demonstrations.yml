- - demo_losses
  - pretrain: 0.0073911786172539
    dagger_1: 0.021653771325945856
    dagger_2: 0.036160372905433176
    dagger_3: 0.041972470246255396
    dagger_4: 0.046693511754274365
    dagger_5: 0.02335926590487361
    dagger_6: 0.021948711238801478
    dagger_7: 0.018844146151095628
    dagger_8: 0.017518209582194685
    dagger_9: 0.01639401682652533
    dagger_10: 0.012964954897761345
    dagger_11: 0.012404340179637074
    dagger_12: 0.010684122322127223
    dagger_13: 0.009639365868642925
    dagger_14: 0.008957512774504722
    dagger_15: 0.009693201794289053
- - demonstration_episodes
  - 680
- - kept
  - dagger_13
- - validation
  - pretrain:
      return: 13573.888687047027
      fairness_ue: 0.7830800473853444
    dagger_1:
      return: 13334.301813075443
      fairness_ue: 0.8511660642952255
    dagger_2:
      return: 13206.620310990347
      fairness_ue: 0.8095889295889296
    dagger_3:
      return: 14154.859515499702
      fairness_ue: 0.8854160846138496
    dagger_4:
      return: 15536.417258372103
      fairness_ue: 0.9153188482600247
    dagger_5:
      return: 16634.649328244537
      fairness_ue: 0.9041661721068249
    dagger_6:
      return: 17034.961459143095
      fairness_ue: 0.9255920572346328
    dagger_7:
      return: 17087.14604776776
      fairness_ue: 0.923355587808418
    dagger_8:
      return: 17954.07596728712
      fairness_ue: 0.9328744718549816
    dagger_9:
      return: 18170.861162803638
      fairness_ue: 0.9390176979009466
    dagger_10:
      return: 16685.854404131907
      fairness_ue: 0.9269544507293838
    dagger_11:
      return: 17892.54807924294
      fairness_ue: 0.9377996944020003
    dagger_12:
      return: 18303.18784156929
      fairness_ue: 0.9357077131258458
    dagger_13:
      return: 18428.24600073534
      fairness_ue: 0.9294277785119598
    dagger_14:
      return: 17661.35630113173
      fairness_ue: 0.9144277394013274
    dagger_15:
      return: 18353.094673677697
      fairness_ue: 0.9127813108371188
