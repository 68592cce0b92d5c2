- - demo_losses
  - pretrain: 0.007634760192595422
    dagger_1: 0.02111209505237639
    dagger_2: 0.027151513546705246
    dagger_3: 0.03305557928979397
    dagger_4: 0.021130238212645053
    dagger_5: 0.022406545653939246
    dagger_6: 0.02117712527513504
    dagger_7: 0.019239886812865734
    dagger_8: 0.019092834526672958
    dagger_9: 0.019252219162881376
    dagger_10: 0.018020861092954876
    dagger_11: 0.016104892874136568
    dagger_12: 0.013998866276815534
    dagger_13: 0.013323700008913874
    dagger_14: 0.01156678025610745
    dagger_15: 0.01191663288511336
- - demonstration_episodes
  - 680
- - kept
  - dagger_12
- - validation
  - pretrain:
      return: 13314.502199882394
      fairness_ue: 0.7757372262773723
    dagger_1:
      return: 13938.721713275985
      fairness_ue: 0.8661952313022213
    dagger_2:
      return: 15471.781521745812
      fairness_ue: 0.8775701562762561
    dagger_3:
      return: 15066.166041842476
      fairness_ue: 0.8712762787617944
    dagger_4:
      return: 15453.190999416223
      fairness_ue: 0.8789806451612904
    dagger_5:
      return: 15931.609073524209
      fairness_ue: 0.900282834361366
    dagger_6:
      return: 16748.03152531211
      fairness_ue: 0.8979011805859204
    dagger_7:
      return: 17803.284224170988
      fairness_ue: 0.9140858895705521
    dagger_8:
      return: 17564.39738253915
      fairness_ue: 0.923439741245957
    dagger_9:
      return: 18735.61944029689
      fairness_ue: 0.9220120776050367
    dagger_10:
      return: 18145.654621935493
      fairness_ue: 0.9186310075466702
    dagger_11:
      return: 18412.509981017116
      fairness_ue: 0.9249510124101894
    dagger_12:
      return: 18993.991746312815
      fairness_ue: 0.9403321224701608
    dagger_13:
      return: 18243.860657819037
      fairness_ue: 0.9420888585099111
    dagger_14:
      return: 18060.59481209326
      fairness_ue: 0.9374720174720175
    dagger_15:
      return: 18010.936158260072
      fairness_ue: 0.9364623226339717
