if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {
  set terminal pngcairo size 900,700 enhanced font 'Sans,10'
} else {
  set terminal png size 900,700 enhanced
}
set encoding utf8
set output 'fig10_world_yaw.png'
set multiplot layout 2,1 title 'Fig. 10: world yaw of the vehicle, autocal (accurate configuration) vs magnetometer compass (WMM declination), simulated iPhone 4S'
set grid
set key below horizontal
set xrange [87:600]
set xlabel 'time (s)'
set ylabel 'heading (deg from true north, unwrapped)'
plot 'fig10_world_yaw.dat' u 1:2 w l lw 3 lc rgb '#1a9e1a' t 'true heading', '' u 1:4 w l lw 1 lc rgb '#d81f1f' t 'compass (magnetometer)', '' u 1:3 w l lw 1.5 lc rgb '#1f4fd8' t 'autocal (GNSS course + attitude + mount)'
set ylabel 'minus true heading (deg)'
set yrange [-30:30]
plot 'fig10_world_yaw.dat' u 1:6 w l lw 1 lc rgb '#d81f1f' t 'compass: mean +3.7, rms 11.6 deg', '' u 1:5 w l lw 1.5 lc rgb '#1f4fd8' t 'autocal: mean -0.21, rms 1.40 deg', 0 w l dt 2 lc rgb '#1a9e1a' notitle
unset multiplot
