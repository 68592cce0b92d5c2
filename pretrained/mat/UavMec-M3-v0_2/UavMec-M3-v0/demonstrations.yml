- - demo_losses
  - pretrain: 0.012653401475399733
    dagger_1: 0.030674349814653397
    dagger_2: 0.03215354511514306
    dagger_3: 0.03552851634100079
    dagger_4: 0.029096974451094867
    dagger_5: 0.02751526204869151
    dagger_6: 0.026348067224025728
    dagger_7: 0.027748636677861215
    dagger_8: 0.0265919797308743
    dagger_9: 0.02671366348862648
    dagger_10: 0.02742167865857482
    dagger_11: 0.02748294087126851
    dagger_12: 0.0271263219229877
    dagger_13: 0.02794159546494484
    dagger_14: 0.024544023126363754
    dagger_15: 0.02461206618696451
- - demonstration_episodes
  - 680
- - kept
  - dagger_15
- - validation
  - pretrain:
      return: 8236.800575102672
      fairness_ue: 0.7160203340595498
    dagger_1:
      return: 9085.25542824471
      fairness_ue: 0.6738849449204406
    dagger_2:
      return: 9970.073950401682
      fairness_ue: 0.8227903780068728
    dagger_3:
      return: 10657.162908432843
      fairness_ue: 0.8351793721973094
    dagger_4:
      return: 11019.90516115641
      fairness_ue: 0.88324370223606
    dagger_5:
      return: 10303.596041441851
      fairness_ue: 0.8662267546490702
    dagger_6:
      return: 10822.58666898332
      fairness_ue: 0.8734256854256854
    dagger_7:
      return: 10849.735422880076
      fairness_ue: 0.8819209691375829
    dagger_8:
      return: 10971.782750443515
      fairness_ue: 0.8764610483637417
    dagger_9:
      return: 10855.276920509648
      fairness_ue: 0.869877667140825
    dagger_10:
      return: 11027.853491976712
      fairness_ue: 0.8784963715529753
    dagger_11:
      return: 10861.129436354102
      fairness_ue: 0.8787604290822407
    dagger_12:
      return: 10873.889117742416
      fairness_ue: 0.8937292734398553
    dagger_13:
      return: 10796.223327774815
      fairness_ue: 0.8829700598802395
    dagger_14:
      return: 11984.243502270936
      fairness_ue: 0.9261898359774133
    dagger_15:
      return: 12117.578701918581
      fairness_ue: 0.9308707124010555
