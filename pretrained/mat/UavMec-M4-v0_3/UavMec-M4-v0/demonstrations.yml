- - demo_losses
  - pretrain: 0.006106159719638527
    dagger_1: 0.02658990040421486
    dagger_2: 0.03217627627775073
    dagger_3: 0.023809213042259216
    dagger_4: 0.02105091406032443
    dagger_5: 0.016819329047575594
    dagger_6: 0.014551905011758208
    dagger_7: 0.012846632245928049
    dagger_8: 0.012668650522828102
    dagger_9: 0.012077001528814435
    dagger_10: 0.011271169260144234
    dagger_11: 0.010465353140607475
    dagger_12: 0.009302386646158994
    dagger_13: 0.00942434265743941
    dagger_14: 0.008342767446301878
    dagger_15: 0.007127039385959506
- - demonstration_episodes
  - 680
- - kept
  - dagger_15
- - validation
  - pretrain:
      return: 12194.533840993248
      fairness_ue: 0.6415266472124098
    dagger_1:
      return: 15814.571188657592
      fairness_ue: 0.9021069281872826
    dagger_2:
      return: 16062.692441285697
      fairness_ue: 0.9171157088122606
    dagger_3:
      return: 17104.556368076443
      fairness_ue: 0.9177671809256662
    dagger_4:
      return: 17309.61536487889
      fairness_ue: 0.9216252631578947
    dagger_5:
      return: 18241.427734030105
      fairness_ue: 0.9289199355185385
    dagger_6:
      return: 18886.81556313415
      fairness_ue: 0.9394572025052192
    dagger_7:
      return: 18621.993025089454
      fairness_ue: 0.9225029118674777
    dagger_8:
      return: 18476.56037495738
      fairness_ue: 0.9252367399741268
    dagger_9:
      return: 17193.51638145509
      fairness_ue: 0.911874383889593
    dagger_10:
      return: 18322.36204727801
      fairness_ue: 0.9377693965517241
    dagger_11:
      return: 18537.158117879895
      fairness_ue: 0.927373935821873
    dagger_12:
      return: 18228.57829912215
      fairness_ue: 0.9277113837224641
    dagger_13:
      return: 18536.754010182718
      fairness_ue: 0.9436640813051618
    dagger_14:
      return: 18373.066371770044
      fairness_ue: 0.9353339456764204
    dagger_15:
      return: 18915.329989947073
      fairness_ue: 0.9428485087373538
