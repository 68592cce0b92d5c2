- - demo_losses
  - pretrain: 0.0011112700088415294
    dagger_1: 0.0014010049914941192
    dagger_2: 0.0012715391168603674
    dagger_3: 0.0008793756051454693
    dagger_4: 0.0006348415961838327
    dagger_5: 0.0005113894000533036
    dagger_6: 0.0004420648972154595
    dagger_7: 0.0002996762350085191
    dagger_8: 0.0003244035883108154
- - demonstration_episodes
  - 400
- - kept
  - dagger_5
- - validation
  - pretrain:
      return: 20843.910333159045
      fairness_ue: 0.9380761329305136
    dagger_1:
      return: 21131.82594335249
      fairness_ue: 0.9424695609396139
    dagger_2:
      return: 20799.66070300986
      fairness_ue: 0.9374460867458202
    dagger_3:
      return: 21333.977189673846
      fairness_ue: 0.9368629332054204
    dagger_4:
      return: 21302.696612612548
      fairness_ue: 0.936556637378295
    dagger_5:
      return: 21698.927829326174
      fairness_ue: 0.9411677106724974
    dagger_6:
      return: 21611.43584971543
      fairness_ue: 0.9400566639121709
    dagger_7:
      return: 21425.8533335359
      fairness_ue: 0.939937836222355
    dagger_8:
      return: 21349.204784921894
      fairness_ue: 0.9397505995203836
