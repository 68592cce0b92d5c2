- - demo_losses
  - pretrain: 0.05225672755390406
    dagger_1: 0.06362383548170328
    dagger_2: 0.07120676565915346
    dagger_3: 0.07657614700496197
    dagger_4: 0.07531905241310596
    dagger_5: 0.07902460262179374
    dagger_6: 0.07995884209871292
    dagger_7: 0.08477111913263798
    dagger_8: 0.08532631881535054
- - demonstration_episodes
  - 480
- - kept
  - dagger_7
- - validation
  - pretrain:
      return: 10486.693766960238
      fairness_ue: 0.8314669174572675
    dagger_1:
      return: 10622.746533662861
      fairness_ue: 0.8426211638100056
    dagger_2:
      return: 10527.492257842232
      fairness_ue: 0.8495602090101597
    dagger_3:
      return: 10204.854677616135
      fairness_ue: 0.8268285369658626
    dagger_4:
      return: 10924.832964221172
      fairness_ue: 0.8153613590683614
    dagger_5:
      return: 10887.024529891587
      fairness_ue: 0.8275248901965998
    dagger_6:
      return: 11067.94600239622
      fairness_ue: 0.8316797193161701
    dagger_7:
      return: 11130.993400926405
      fairness_ue: 0.855986229394175
    dagger_8:
      return: 10619.499393782622
      fairness_ue: 0.8088993664105091
