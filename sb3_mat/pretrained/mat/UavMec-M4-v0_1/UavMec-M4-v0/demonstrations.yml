- - demo_losses
  - pretrain: 0.0011004618264269083
    dagger_1: 0.0013622423296328634
    dagger_2: 0.0010826189460931346
    dagger_3: 0.0007728294125990943
    dagger_4: 0.0007650923103210516
    dagger_5: 0.0005111019377363846
    dagger_6: 0.00043495094985701143
    dagger_7: 0.0004604456323431805
    dagger_8: 0.00030248154333094133
- - demonstration_episodes
  - 400
- - kept
  - dagger_7
- - validation
  - pretrain:
      return: 21279.105248251253
      fairness_ue: 0.9342034548944338
    dagger_1:
      return: 21499.020768855942
      fairness_ue: 0.936556637378295
    dagger_2:
      return: 21300.73267384289
      fairness_ue: 0.9370876814201752
    dagger_3:
      return: 21692.948861252415
      fairness_ue: 0.9406529044647144
    dagger_4:
      return: 21833.02573032651
      fairness_ue: 0.9387417218543046
    dagger_5:
      return: 21313.707037075546
      fairness_ue: 0.9417818889970788
    dagger_6:
      return: 21603.02787278079
      fairness_ue: 0.9385387261297592
    dagger_7:
      return: 21905.895013468064
      fairness_ue: 0.9402786633604912
    dagger_8:
      return: 21379.27947549769
      fairness_ue: 0.9375776547074404
