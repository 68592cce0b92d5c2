- - demo_losses
  - pretrain: 0.08281098373234272
    dagger_1: 0.08961413964629174
    dagger_2: 0.0966967410594225
    dagger_3: 0.09936852440237999
    dagger_4: 0.10206460952758789
    dagger_5: 0.10787439204752446
    dagger_6: 0.10992583237588406
    dagger_7: 0.11595190867781639
    dagger_8: 0.11994701698422432
- - demonstration_episodes
  - 480
- - kept
  - dagger_5
- - validation
  - pretrain:
      return: 13328.4893095291
      fairness_ue: 0.8540050591804536
    dagger_1:
      return: 13655.797763350336
      fairness_ue: 0.8642623294556382
    dagger_2:
      return: 13103.512921954007
      fairness_ue: 0.8707888870956697
    dagger_3:
      return: 13845.00191001545
      fairness_ue: 0.8387268494637283
    dagger_4:
      return: 14048.413896486216
      fairness_ue: 0.8600541347251764
    dagger_5:
      return: 14133.831145920742
      fairness_ue: 0.8693511758656716
    dagger_6:
      return: 13367.833362901869
      fairness_ue: 0.8663150043243448
    dagger_7:
      return: 13310.774318772459
      fairness_ue: 0.8685428116928909
    dagger_8:
      return: 13691.27912588701
      fairness_ue: 0.8497201910037416
