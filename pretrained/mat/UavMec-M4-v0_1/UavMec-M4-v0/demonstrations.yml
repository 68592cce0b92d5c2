- - demo_losses
  - dagger_1: 0.010429935846477747
    dagger_10: 0.015043400498107075
    dagger_11: 0.014623500956222415
    dagger_12: 0.013353047780692578
    dagger_13: 0.013353789439424873
    dagger_14: 0.012827969016507268
    dagger_15: 0.012452486995607614
    dagger_2: 0.016108383079990744
    dagger_3: 0.01711415756493807
    dagger_4: 0.015834395168349148
    dagger_5: 0.014794131722301245
    dagger_6: 0.015234773624688386
    dagger_7: 0.015390544952824712
    dagger_8: 0.015157128497958184
    dagger_9: 0.015338115189224481
    pretrain: 0.0058602397516369815
- - demonstration_episodes
  - 680
- - kept
  - dagger_15
- - validation
  - dagger_1:
      fairness_ue: 0.8016497738967722
      return: 14529.54395541014
    dagger_10:
      fairness_ue: 0.9054841425764805
      return: 17088.557128322966
    dagger_11:
      fairness_ue: 0.9051048951048951
      return: 18657.713517923487
    dagger_12:
      fairness_ue: 0.9090086426029487
      return: 18646.770511675597
    dagger_13:
      fairness_ue: 0.9166331860184813
      return: 18277.75927925959
    dagger_14:
      fairness_ue: 0.918983405200575
      return: 18599.02576073965
    dagger_15:
      fairness_ue: 0.9167149276085871
      return: 18911.95218782345
    dagger_2:
      fairness_ue: 0.8510225763612218
      return: 15243.660540785868
    dagger_3:
      fairness_ue: 0.8817088879347359
      return: 16201.611876381881
    dagger_4:
      fairness_ue: 0.859450813871196
      return: 15960.1799979185
    dagger_5:
      fairness_ue: 0.8931087289433385
      return: 16049.677824453222
    dagger_6:
      fairness_ue: 0.9019294117647059
      return: 15400.642672661339
    dagger_7:
      fairness_ue: 0.8999274755927475
      return: 17136.65635128922
    dagger_8:
      fairness_ue: 0.8906757822771496
      return: 17480.42792835115
    dagger_9:
      fairness_ue: 0.8890162579222927
      return: 16938.668506976974
    pretrain:
      fairness_ue: 0.7052678793919761
      return: 14258.356760983399
