- - demo_losses
  - pretrain: 0.05777080658823252
    dagger_1: 0.07031993445008994
    dagger_2: 0.07051473949104548
    dagger_3: 0.0718522609770298
    dagger_4: 0.07170399140566587
    dagger_5: 0.07385147299617528
    dagger_6: 0.08358236838132144
    dagger_7: 0.08118296321481466
    dagger_8: 0.08540942158550024
- - demonstration_episodes
  - 480
- - kept
  - dagger_2
- - validation
  - pretrain:
      return: 10150.20622273129
      fairness_ue: 0.8401756785155496
    dagger_1:
      return: 10493.468681653045
      fairness_ue: 0.8320128545916463
    dagger_2:
      return: 10957.968773649545
      fairness_ue: 0.8529713444111005
    dagger_3:
      return: 10040.642730275746
      fairness_ue: 0.8315859373424521
    dagger_4:
      return: 10599.165354061664
      fairness_ue: 0.84880351093406
    dagger_5:
      return: 10740.608726873517
      fairness_ue: 0.8441845143057328
    dagger_6:
      return: 10525.743285482782
      fairness_ue: 0.8648107435098581
    dagger_7:
      return: 10858.274272842795
      fairness_ue: 0.8527166195414235
    dagger_8:
      return: 10205.237012474809
      fairness_ue: 0.8564550359074821
