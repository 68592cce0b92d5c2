- - demo_losses
  - pretrain: 0.0013395141734508797
    dagger_1: 0.0015922806656453758
    dagger_2: 0.0013719452143413945
    dagger_3: 0.001095126808504574
    dagger_4: 0.0008820705296238885
    dagger_5: 0.0005936332931742072
    dagger_6: 0.0006125743390293792
    dagger_7: 0.0005048231896944344
    dagger_8: 0.0004318188763863873
- - demonstration_episodes
  - 400
- - kept
  - dagger_6
- - validation
  - pretrain:
      return: 12822.93274436055
      fairness_ue: 0.9125379170879676
    dagger_1:
      return: 12782.549308354442
      fairness_ue: 0.910116923076923
    dagger_2:
      return: 13365.2749432491
      fairness_ue: 0.9249675200611387
    dagger_3:
      return: 13236.623543057234
      fairness_ue: 0.9160625715375811
    dagger_4:
      return: 13537.342240600321
      fairness_ue: 0.9183145860224968
    dagger_5:
      return: 13328.064045513336
      fairness_ue: 0.9149218897044984
    dagger_6:
      return: 13561.821869649943
      fairness_ue: 0.9240089418777944
    dagger_7:
      return: 13193.32537548521
      fairness_ue: 0.9189289117591004
    dagger_8:
      return: 13146.616716545544
      fairness_ue: 0.9100704091341579
