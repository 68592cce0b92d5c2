- - demo_losses
  - pretrain: 0.00585770167876035
    dagger_1: 0.016306386273354293
    dagger_2: 0.016422541439533235
    dagger_3: 0.019778854176402093
    dagger_4: 0.01992072768509388
    dagger_5: 0.015250443760305644
    dagger_6: 0.014868704285472632
    dagger_7: 0.013126505240797996
    dagger_8: 0.011739259986206889
    dagger_9: 0.010503367627970875
    dagger_10: 0.01100222353823483
    dagger_11: 0.01103412133641541
    dagger_12: 0.009283262612298131
    dagger_13: 0.009313525399193168
    dagger_14: 0.0097594491019845
    dagger_15: 0.008452025223523379
- - demonstration_episodes
  - 680
- - kept
  - dagger_15
- - validation
  - pretrain:
      return: 13459.465707161453
      fairness_ue: 0.7939050535987748
    dagger_1:
      return: 15976.490405128687
      fairness_ue: 0.8757924222320507
    dagger_2:
      return: 15563.335134220662
      fairness_ue: 0.8687047268262738
    dagger_3:
      return: 15834.48871770054
      fairness_ue: 0.8701351543605065
    dagger_4:
      return: 17435.23382740815
      fairness_ue: 0.8933867788145617
    dagger_5:
      return: 16347.903066676769
      fairness_ue: 0.855995069168607
    dagger_6:
      return: 17010.92558938458
      fairness_ue: 0.9058347775852109
    dagger_7:
      return: 16107.014215593506
      fairness_ue: 0.8775861053871062
    dagger_8:
      return: 16939.2701388052
      fairness_ue: 0.9096502667457025
    dagger_9:
      return: 16903.035126773208
      fairness_ue: 0.9163915602124301
    dagger_10:
      return: 17656.79690745609
      fairness_ue: 0.9032857736528606
    dagger_11:
      return: 17559.242980696443
      fairness_ue: 0.9054370489174017
    dagger_12:
      return: 17431.452075804616
      fairness_ue: 0.9088692041522491
    dagger_13:
      return: 17548.953420436526
      fairness_ue: 0.9080837184017396
    dagger_14:
      return: 18213.80896158806
      fairness_ue: 0.9206327077747989
    dagger_15:
      return: 18219.366446339343
      fairness_ue: 0.9015634517766498
