- - demo_losses
  - pretrain: 0.011965416497550905
    dagger_1: 0.013381246319040656
    dagger_2: 0.013601184440776706
    dagger_3: 0.01296911561395973
    dagger_4: 0.012174234152771532
    dagger_5: 0.012470850087702275
    dagger_6: 0.012019106484949589
    dagger_7: 0.012202481594868005
    dagger_8: 0.011912915925495326
- - demonstration_episodes
  - 400
- - kept
  - dagger_8
- - validation
  - pretrain:
      return: 10993.42247929014
      fairness_ue: 0.8665040650406504
    dagger_1:
      return: 12437.692617460063
      fairness_ue: 0.908120240480962
    dagger_2:
      return: 12800.23501137562
      fairness_ue: 0.907968992248062
    dagger_3:
      return: 12903.274788412487
      fairness_ue: 0.9176223776223776
    dagger_4:
      return: 12924.187541154795
      fairness_ue: 0.9149454754161087
    dagger_5:
      return: 13058.132681369612
      fairness_ue: 0.9183789911203476
    dagger_6:
      return: 13024.821966695035
      fairness_ue: 0.9157073170731708
    dagger_7:
      return: 13009.921073708758
      fairness_ue: 0.9145776105362182
    dagger_8:
      return: 13076.056542264603
      fairness_ue: 0.91536384096024
