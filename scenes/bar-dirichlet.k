$ Written by scripts/bar-decks.py.
*KEYWORD
*TITLE
Seed example 1: bar 0.1 x 0.1 x 1.0, left layer held at T = 1 (as bar-dirichlet.toml)
*CONTROL_SOLUTION
$     SOLN
         1
*CONTROL_TERMINATION
$   ENDTIM
       0.1
*DATABASE_BINARY_D3PLOT
$       DT
     0.025
*PART
bar
$      PID     SECID       MID     EOSID      HGID      GRAV    ADPOPT      TMID
         1         1                                                           1
*SECTION_SPH
$    SECID      CSLH
         1       1.3
*MAT_THERMAL_ISOTROPIC_TITLE
bar
$     TMID       TRO     TGRLC    TGMULT
         1       1.0
$       HC        TC
       1.0       1.0
*INCLUDE
bar-particles.k
*SET_NODE_LIST_TITLE
hot end layer
$      SID
         1
$     NID1      NID2 ...
         1       101       201       301       401       501       601       701
       801       901      1001      1101      1201      1301      1401      1501
      1601      1701      1801      1901      2001      2101      2201      2301
      2401      2501      2601      2701      2801      2901      3001      3101
      3201      3301      3401      3501      3601      3701      3801      3901
      4001      4101      4201      4301      4401      4501      4601      4701
      4801      4901      5001      5101      5201      5301      5401      5501
      5601      5701      5801      5901      6001      6101      6201      6301
      6401      6501      6601      6701      6801      6901      7001      7101
      7201      7301      7401      7501      7601      7701      7801      7901
      8001      8101      8201      8301      8401      8501      8601      8701
      8801      8901      9001      9101      9201      9301      9401      9501
      9601      9701      9801      9901
*BOUNDARY_TEMPERATURE_SET_ID
$       ID   HEADING
         1hot end
$     NSID      LCID     CMULT
         1         0       1.0
*DATABASE_HISTORY_NODE_ID
$       ID   HEADING
      4411x0.105
      4426x0.255
      4451x0.505
*END
