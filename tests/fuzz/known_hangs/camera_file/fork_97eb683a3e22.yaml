%YAML:1.ra_matr.1Ix: !!opencv-matrix
   ro#--.1#--=--nIcols: 3
   dt: d20
de=--nIptpth:  !!opencration(128 ]
